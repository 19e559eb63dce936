"""Many frames: batches of scenes and modes, animations, their manifest, and running them on Dask."""
