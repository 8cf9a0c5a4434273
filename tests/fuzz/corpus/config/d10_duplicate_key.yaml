seed: 1
env:
  name: ant
  name: hopper
