from roscert.cli import main

# Guarded: Dask's worker processes (spawned) re-import the main module.
if __name__ == "__main__":
    raise SystemExit(main())
