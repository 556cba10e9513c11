"""The simulated world: table scene, assets, offscreen rendering, the demonstrator's body and script."""
