"""Robot descriptions shipped with dfgym (URDF files); see ``dfgym._assets.asset_path``."""
