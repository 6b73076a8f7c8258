"""The LCM seam: the same controllers against a Panda over drake-franka-driver's messages
(`erg-drake serve`, `sim-robot`, `people`, `run --lcm`)."""
