"""beaconpursuit: beacon-referenced cyclic constant-bearing pursuit (Galloway and Dey).

The public API, listed explicitly. Heavy optional libraries (xarray, matplotlib) are imported
only inside the functions that need them, so ``import beaconpursuit`` stays fast.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import BeaconPursuitError as BeaconPursuitError
from .errors import CoincidentAgentsError as CoincidentAgentsError
from .errors import CollisionError as CollisionError
from .errors import IntegrationError as IntegrationError
from .errors import InvalidParameterError as InvalidParameterError
from .errors import ScenarioError as ScenarioError
from .errors import ShapeError as ShapeError
from .params import PursuitParams as PursuitParams
from .system.control import u_beacon as u_beacon
from .system.control import u_cb as u_cb
from .system.control import u_shape as u_shape
from .system.control import u_top_level as u_top_level
from .system.dynamics import full_rhs as full_rhs
from .system.dynamics import shape_rhs as shape_rhs
from .system.dynamics import shape_rhs_simplified as shape_rhs_simplified
from .system.shape import constraint_residuals as constraint_residuals
from .system.shape import shape_from_state as shape_from_state
from .system.shape import state_from_shape as state_from_shape
