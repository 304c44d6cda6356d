"""What goes to and from disk: TOML scenarios, NetCDF trajectories."""
