"""Scene specs (engine-agnostic data), the catalog of named scenes and presets, and the
engine builders (MuJoCo, PyBullet) that turn a scene's rig into a world."""
