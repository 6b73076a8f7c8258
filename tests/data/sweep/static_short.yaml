# 16 short random static-obstacle cases (tests: kill and resume).
base: static_safety_base.yaml
duration: 1.5
random: {kind: static_obstacles, count: 16, seed: 100}
