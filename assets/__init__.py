"""symgrasp.assets: the ADEPT-1's MJCF (`adept1/`) and the sample object meshes
(`objects/`), shipped as package data and found through `importlib.resources`."""
