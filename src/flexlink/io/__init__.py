"""Files: model files (TOML), results (NetCDF-4), VTK export."""
