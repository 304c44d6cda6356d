r"""The explorer's setting and what the page computes from it (no Panel or Bokeh here).

A :class:`Setting` holds everything the page's inputs hold; its defaults are Figure 2
(``examples/circling.toml``). The functions take a setting and return frozen results:

* :mod:`.setting` - :class:`Setting`; :func:`parse_alpha` and :func:`format_alpha` (the alpha
  text box both ways); :func:`with_n`, :func:`move_to` (a click on the map) and
  :func:`set_axes`.
* :mod:`.scenario` - :func:`scenario_toml`, :func:`scenario_of`, :func:`command_text`: the
  setting as a scenario file, validated the command line's way (the text is read back with
  :func:`~beaconpursuit.files.scenario.parse_scenario`, so a bad value gets the one-line
  message ``beaconpursuit run`` would print), and as a shell command that reproduces the run;
  :func:`setting_from_scenario` and :func:`preset`.
* :mod:`.equilibria` - :func:`theory_of`: the leftmost-branch circling equilibria (Theorem 1)
  with their verdicts (Theorem 2, corrected).
* :mod:`.stability_map` - :func:`map_of`: the stability map over two parameters (closed
  forms), and what it shows with per-agent alpha_i.
* :mod:`.portrait` - :func:`portrait_of`: the pure-shape phase portrait of Figure 5 (n = 3).
* :mod:`.motion` - :func:`motion_of`: one run from the seed, with what it settled on;
  :func:`picture_png`.

The modules import one another in that order, each only from those above it.

More names, for the page:

* ``Setting.initial`` ("random" | "ring"), ``Setting.direction`` (+1 | -1, ring start),
  ``Setting.min_separation`` (random start), ``Setting.save_every`` (frames kept).
* :func:`theory_key` (:data:`THEORY_FIELDS`): equal keys, equal :func:`theory_of`.
* :func:`with_n`: the setting for another n, a per-agent alpha's pattern kept.
* :data:`BEACONS`, :data:`GRAPHS`, :data:`INITIAL_KINDS`: the choices of those fields.
* :data:`PRESETS` (the names) and :func:`preset` (name -> Setting): "Figure 2", "Figure 4",
  "Moving beacon", "Pure pursuit (lambda = 0)".
* :data:`MAP_AXES`, :data:`MAP_RANGES` and :func:`set_axes` (new axes with their default
  ranges).
* ``Theory.reason`` (why the list is empty), ``EquilibriumRow.label`` and ``.frequency``.
* ``MapData.note`` (a line to show under the map, or None), ``MapData.point_verdict``.
* ``map_of(setting, motion=...)``: with ``map_m`` None the map shows the winding number the
  given run settled on.
* ``Motion.trajectory`` (the run, for :func:`picture_png`), ``Motion.settled_label``,
  ``Motion.settled_m``, ``Motion.settled_direction``.
* ``portrait_of(setting, k=..., motion=...)``: the manifold M_k (1 or 2), and the run whose
  (kappa_1, rho_1) ``Portrait.run_kappa1`` / ``Portrait.run_rho1`` carry.
"""

from .equilibria import THEORY_FIELDS as THEORY_FIELDS
from .equilibria import EquilibriumRow as EquilibriumRow
from .equilibria import Theory as Theory
from .equilibria import theory_key as theory_key
from .equilibria import theory_of as theory_of
from .motion import Motion as Motion
from .motion import motion_of as motion_of
from .motion import picture_png as picture_png
from .portrait import Portrait as Portrait
from .portrait import portrait_of as portrait_of
from .scenario import PRESETS as PRESETS
from .scenario import command_text as command_text
from .scenario import preset as preset
from .scenario import scenario_of as scenario_of
from .scenario import scenario_toml as scenario_toml
from .scenario import setting_from_scenario as setting_from_scenario
from .setting import BEACONS as BEACONS
from .setting import GRAPHS as GRAPHS
from .setting import INITIAL_KINDS as INITIAL_KINDS
from .setting import MAP_AXES as MAP_AXES
from .setting import MAP_RANGES as MAP_RANGES
from .setting import Setting as Setting
from .setting import format_alpha as format_alpha
from .setting import move_to as move_to
from .setting import parse_alpha as parse_alpha
from .setting import set_axes as set_axes
from .setting import with_n as with_n
from .stability_map import MapData as MapData
from .stability_map import map_of as map_of

__all__ = [
    "BEACONS",
    "GRAPHS",
    "INITIAL_KINDS",
    "MAP_AXES",
    "MAP_RANGES",
    "PRESETS",
    "THEORY_FIELDS",
    "EquilibriumRow",
    "MapData",
    "Motion",
    "Portrait",
    "Setting",
    "Theory",
    "command_text",
    "format_alpha",
    "map_of",
    "motion_of",
    "move_to",
    "parse_alpha",
    "picture_png",
    "portrait_of",
    "preset",
    "scenario_of",
    "scenario_toml",
    "set_axes",
    "setting_from_scenario",
    "theory_key",
    "theory_of",
    "with_n",
]
