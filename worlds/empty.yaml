# A floor only: 40 m x 40 m of parquet centred on the start point, nothing else (no walls, no ceiling).
# For tests of the physics and sensors without obstacles; the front camera sees the floor and, above the
# horizon, nothing (the background). Format: docs/simulator-world.md.
# Texture: woodenFloor from sweethome3d (sweethome3d.jar, GPL-2+), extracted by scripts/extract_textures.py.
name: empty
seed: 1
lighting: {direction: [0.35, 0.55, -1.0], ambient: 0.62, diffuse: 0.38}
materials:
  parquet: {texture: "${textures}/woodenFloor.jpg", package: sweethome3d, tile: 0.75, random_offset: true, random_rotation: quarter}
planes:
  - {name: floor, corner: [-20, -20, 0], u: [40, 0, 0], v: [0, 40, 0], material: parquet, two_sided: false}
