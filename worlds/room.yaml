# The default simulated world: a living room of 8 m x 6 m x 2.8 m (x in [-3, 5], y in [-3, 3], z in [0, 2.8]).
# The drone starts at the origin facing +x (map frame, REP 103: x forward, y left, z up), 5 m from the front wall.
# Format: docs/simulator-world.md. Lengths in metres, angles in degrees, colours R G B in 0..255.
#
# Looking +x (front wall): a bookcase (left), a chest of drawers with two posters above it (right).
# Left wall (+y): brick, a couch with the Solvay conference photo above it.
# Right wall (-y): plain white paint (poor texture) with a window, curtains and a Klimt print.
# Back wall (-x): plain white paint (poor texture) with a door, pictures, a sideboard and a television.
# Floor: herringbone parquet with a rug; a dining table; white ceiling (poor texture) with a lamp.
#
# Textures, their Debian 12 packages and licences (debian/copyright of each package):
#   ${textures}/*  extracted by scripts/extract_textures.py from zip archives:
#     woodenFloor, smallWhiteBricks, wallBeigeTile    sweethome3d (sweethome3d.jar)             GPL-2+
#     books1..4, rug                                  sweethome3d-furniture (KatorLegaz.sh3f)    CC-BY-3.0-US, KatorLegaz
#     american_oak, marble_14, couch/cushion fabric,
#     table_wood                                      sweethome3d-furniture (BlendSwap-CC-0.sh3f) CC0
#     teak, chambord, hoian, curtain                  sweethome3d-furniture (Scopia.sh3f)        CC-BY-3.0, Scopia
#   /usr/share/doc/opencv-doc/examples/data/        opencv-doc (data/*)                        BSD-3-Clause
#     graf1.png, starry_night.jpg, building.jpg, leuvenA.jpg, home.jpg
#   /usr/share/visp-images-data/ViSP-images/        visp-images-data                           GPL-2
#     Klimt/Klimt.ppm, Solvay/Solvay_conference_1927_Version2_1280x881.jpg
name: room
seed: 7
lighting: {direction: [0.35, 0.55, -1.0], ambient: 0.62, diffuse: 0.38}

materials:
  # --- tiled photographic surfaces
  parquet:       {texture: "${textures}/woodenFloor.jpg", package: sweethome3d, tile: 0.75, random_offset: true, random_rotation: quarter}
  bricks:        {texture: "${textures}/smallWhiteBricks.jpg", package: sweethome3d, tile: [0.52, 0.22], random_offset: true}
  oak:           {texture: "${textures}/american_oak.jpg", package: sweethome3d-furniture, tile: 0.9, random_offset: true}
  teak:          {texture: "${textures}/teak.jpg", package: sweethome3d-furniture, tile: [1.2, 0.66], random_offset: true}
  table_wood:    {texture: "${textures}/table_wood.jpg", package: sweethome3d-furniture, tile: 0.5, random_offset: true}
  marble:        {texture: "${textures}/marble_14.jpg", package: sweethome3d-furniture, tile: 0.7, random_offset: true, random_rotation: any}
  couch_fabric:  {texture: "${textures}/couch_fabric.jpg", package: sweethome3d-furniture, tile: 0.45, random_offset: true}
  cushion:       {texture: "${textures}/cushion_fabric.jpg", package: sweethome3d-furniture, tile: 0.4, random_offset: true, random_rotation: any}
  curtain:       {texture: "${textures}/curtain.jpg", package: sweethome3d-furniture, tile: 0.6, random_offset: true}
  # --- stretched once over a surface (pictures, books, rug, door)
  books1:        {texture: "${textures}/books1.jpg", package: sweethome3d-furniture, tile: fit}
  books2:        {texture: "${textures}/books2.jpg", package: sweethome3d-furniture, tile: fit}
  books3:        {texture: "${textures}/books3.jpg", package: sweethome3d-furniture, tile: fit}
  books4:        {texture: "${textures}/books4.jpg", package: sweethome3d-furniture, tile: fit}
  rug:           {texture: "${textures}/rug.jpg", package: sweethome3d-furniture, tile: fit}
  chambord:      {texture: "${textures}/chambord.jpg", package: sweethome3d-furniture, tile: fit}
  hoian:         {texture: "${textures}/hoian.jpg", package: sweethome3d-furniture, tile: fit}
  door:          {texture: "${textures}/table_wood.jpg", package: sweethome3d-furniture, tile: fit, brightness: 0.9}
  graf:          {texture: /usr/share/doc/opencv-doc/examples/data/graf1.png, package: opencv-doc, tile: fit}
  starry_night:  {texture: /usr/share/doc/opencv-doc/examples/data/starry_night.jpg, package: opencv-doc, tile: fit}
  building:      {texture: /usr/share/doc/opencv-doc/examples/data/building.jpg, package: opencv-doc, tile: fit}
  home:          {texture: /usr/share/doc/opencv-doc/examples/data/home.jpg, package: opencv-doc, tile: fit}
  window_view:   {texture: /usr/share/doc/opencv-doc/examples/data/leuvenA.jpg, package: opencv-doc, tile: fit}
  klimt:         {texture: /usr/share/visp-images-data/ViSP-images/Klimt/Klimt.ppm, package: visp-images-data, tile: fit}
  solvay:        {texture: /usr/share/visp-images-data/ViSP-images/Solvay/Solvay_conference_1927_Version2_1280x881.jpg, package: visp-images-data, tile: fit}
  # --- flat colours: the deliberately poor-texture regions (painted walls, ceiling) and trim
  white_paint:   {colour: [236, 233, 226], noise: 1.5, tile: 1.5}
  ceiling_paint: {colour: [243, 242, 238], noise: 1.0, tile: 1.5}
  trim:          {colour: [226, 224, 218], noise: 1.0, tile: 0.5}
  frame_black:   {colour: [34, 30, 28], noise: 2.0, tile: 0.5}
  frame_gold:    {colour: [170, 138, 80], noise: 5.0, tile: 0.3}
  shelf_back:    {colour: [58, 40, 28], noise: 3.0, tile: 0.5}
  lamp:          {colour: [252, 250, 240], noise: 0.5, tile: 0.5}
  tv_frame:      {colour: [28, 28, 30], noise: 1.0, tile: 0.5}
  tv_screen:     {colour: [14, 15, 18], noise: 0.5, tile: 0.5}

planes:
  # --- the room shell (one-sided, facing inwards, so the ceiling never counts as a floor)
  - {name: floor, corner: [-3, -3, 0], u: [8, 0, 0], v: [0, 6, 0], material: parquet, two_sided: false}
  - {name: ceiling, corner: [-3, -3, 2.8], u: [0, 6, 0], v: [8, 0, 0], material: ceiling_paint, two_sided: false}
  - {name: wall_front, corner: [5, 3, 0], u: [0, -6, 0], v: [0, 0, 2.8], material: white_paint, two_sided: false}
  - {name: wall_left, corner: [-3, 3, 0], u: [8, 0, 0], v: [0, 0, 2.8], material: bricks, two_sided: false}
  - {name: wall_right, corner: [5, -3, 0], u: [-8, 0, 0], v: [0, 0, 2.8], material: white_paint, two_sided: false}
  - {name: wall_back, corner: [-3, -3, 0], u: [0, 6, 0], v: [0, 0, 2.8], material: white_paint, two_sided: false}
  - {name: rug, centre: [1.3, 0.2, 0.004], u: [0, -1.6, 0], v: [2.24, 0, 0], material: rug, two_sided: false}

  # --- front wall (x = 5, facing -x: u = [0, -w, 0] runs left to right seen from the room)
  - {name: starry_frame, centre: [4.994, -1.85, 1.62], u: [0, -1.02, 0], v: [0, 0, 0.84], material: frame_gold, two_sided: false}
  - {name: starry_night, centre: [4.990, -1.85, 1.62], u: [0, -0.90, 0], v: [0, 0, 0.72], material: starry_night, two_sided: false}
  - {name: graf_frame, centre: [4.994, -0.70, 1.58], u: [0, -0.84, 0], v: [0, 0, 0.69], material: frame_black, two_sided: false}
  - {name: graf, centre: [4.990, -0.70, 1.58], u: [0, -0.75, 0], v: [0, 0, 0.60], material: graf, two_sided: false}

  # --- bookcase: dark interior, oak shelf boards, then two strips of books per shelf (x = 4.65 is its front)
  - {name: bookcase_inside, corner: [4.648, 2.38, 0.04], u: [0, -1.76, 0], v: [0, 0, 1.92], material: shelf_back, two_sided: false}
  - {name: shelf_0, corner: [4.646, 2.38, 0.055], u: [0, -1.76, 0], v: [0, 0, 0.025], material: oak, two_sided: false}
  - {name: shelf_1, corner: [4.646, 2.38, 0.435], u: [0, -1.76, 0], v: [0, 0, 0.025], material: oak, two_sided: false}
  - {name: shelf_2, corner: [4.646, 2.38, 0.815], u: [0, -1.76, 0], v: [0, 0, 0.025], material: oak, two_sided: false}
  - {name: shelf_3, corner: [4.646, 2.38, 1.195], u: [0, -1.76, 0], v: [0, 0, 0.025], material: oak, two_sided: false}
  - {name: shelf_4, corner: [4.646, 2.38, 1.575], u: [0, -1.76, 0], v: [0, 0, 0.025], material: oak, two_sided: false}
  - {name: books_r0a, corner: [4.644, 2.37, 0.08], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books4, two_sided: false}
  - {name: books_r0b, corner: [4.644, 1.52, 0.08], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books3, two_sided: false}
  - {name: books_r1a, corner: [4.644, 2.37, 0.46], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books2, two_sided: false}
  - {name: books_r1b, corner: [4.644, 1.52, 0.46], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books4, two_sided: false}
  - {name: books_r2a, corner: [4.644, 2.37, 0.84], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books3, two_sided: false}
  - {name: books_r2b, corner: [4.644, 1.52, 0.84], u: [0, -0.85, 0], v: [0, 0, 0.22], material: books1, two_sided: false}
  - {name: books_r3a, corner: [4.644, 2.37, 1.22], u: [0, -0.85, 0], v: [0, 0, 0.22], material: books1, two_sided: false}
  - {name: books_r3b, corner: [4.644, 1.52, 1.22], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books2, two_sided: false}
  - {name: books_r4a, corner: [4.644, 2.37, 1.60], u: [0, -0.85, 0], v: [0, 0, 0.30], material: books4, two_sided: false}
  - {name: books_r4b, corner: [4.644, 1.52, 1.60], u: [0, -0.60, 0], v: [0, 0, 0.30], material: books3, two_sided: false}

  # --- left wall (y = 3, facing -y: u = [w, 0, 0])
  - {name: solvay_frame, centre: [1.2, 2.994, 1.62], u: [1.42, 0, 0], v: [0, 0, 1.0], material: frame_black, two_sided: false}
  - {name: solvay, centre: [1.2, 2.990, 1.62], u: [1.30, 0, 0], v: [0, 0, 0.895], material: solvay, two_sided: false}
  - {name: home_frame, centre: [-1.6, 2.994, 1.55], u: [0.72, 0, 0], v: [0, 0, 0.56], material: frame_gold, two_sided: false}
  - {name: home, centre: [-1.6, 2.990, 1.55], u: [0.64, 0, 0], v: [0, 0, 0.48], material: home, two_sided: false}

  # --- right wall (y = -3, facing +y: u = [-w, 0, 0]): window with curtains, a print
  - {name: window_frame, centre: [1.0, -2.994, 1.45], u: [-1.56, 0, 0], v: [0, 0, 1.22], material: trim, two_sided: false}
  - {name: window_view, centre: [1.0, -2.990, 1.45], u: [-1.40, 0, 0], v: [0, 0, 1.05], material: window_view, two_sided: false}
  - {name: curtain_l, corner: [2.25, -2.985, 0.25], u: [-0.5, 0, 0], v: [0, 0, 2.45], material: curtain, two_sided: true}
  - {name: curtain_r, corner: [0.25, -2.985, 0.25], u: [-0.5, 0, 0], v: [0, 0, 2.45], material: curtain, two_sided: true}
  - {name: klimt_frame, centre: [3.6, -2.994, 1.55], u: [-0.68, 0, 0], v: [0, 0, 0.68], material: frame_gold, two_sided: false}
  - {name: klimt, centre: [3.6, -2.990, 1.55], u: [-0.60, 0, 0], v: [0, 0, 0.60], material: klimt, two_sided: false}

  # --- back wall (x = -3, facing +x: u = [0, w, 0]): door and pictures
  - {name: door_frame, corner: [-2.994, 1.30, 0], u: [0, 1.0, 0], v: [0, 0, 2.10], material: trim, two_sided: false}
  - {name: door, corner: [-2.990, 1.35, 0], u: [0, 0.9, 0], v: [0, 0, 2.05], material: door, two_sided: false}
  - {name: building_frame, centre: [-2.994, 0.35, 1.95], u: [0, 0.77, 0], v: [0, 0, 0.56], material: frame_black, two_sided: false}
  - {name: building, centre: [-2.990, 0.35, 1.95], u: [0, 0.70, 0], v: [0, 0, 0.483], material: building, two_sided: false}
  - {name: chambord, centre: [-2.990, -2.3, 1.45], u: [0, 0.45, 0], v: [0, 0, 0.60], material: chambord, two_sided: false}
  - {name: hoian, centre: [-2.990, 0.35, 1.15], u: [0, 0.45, 0], v: [0, 0, 0.60], material: hoian, two_sided: false}

boxes:
  # Furniture. Faces: front +x, back -x, left +y, right -y, top, bottom (of the box's own axes).
  - {name: bookcase, centre: [4.825, 1.5, 1.0], size: [0.35, 1.8, 2.0], material: oak}
  - {name: drawers, centre: [4.77, -1.3, 0.43], size: [0.46, 1.4, 0.86], material: oak, faces: {top: marble}}
  - {name: drawer_gap1, centre: [4.539, -1.3, 0.30], size: [0.004, 1.3, 0.012], material: shelf_back}
  - {name: drawer_gap2, centre: [4.539, -1.3, 0.58], size: [0.004, 1.3, 0.012], material: shelf_back}
  - {name: couch_base, centre: [1.2, 2.58, 0.21], size: [2.2, 0.84, 0.42], material: couch_fabric}
  - {name: couch_back, centre: [1.2, 2.90, 0.64], size: [2.2, 0.18, 0.44], material: couch_fabric}
  - {name: couch_arm_a, centre: [0.2, 2.50, 0.52], size: [0.2, 0.62, 0.20], material: couch_fabric}
  - {name: couch_arm_b, centre: [2.2, 2.50, 0.52], size: [0.2, 0.62, 0.20], material: couch_fabric}
  - {name: cushion_a, centre: [0.75, 2.50, 0.48], size: [0.88, 0.6, 0.12], material: cushion}
  - {name: cushion_b, centre: [1.65, 2.50, 0.48], size: [0.88, 0.6, 0.12], material: cushion}
  - {name: table_top, centre: [2.6, -1.5, 0.735], size: [1.4, 0.8, 0.03], material: teak}
  - {name: table_leg_a, centre: [1.95, -1.85, 0.36], size: [0.05, 0.05, 0.72], material: table_wood}
  - {name: table_leg_b, centre: [3.25, -1.85, 0.36], size: [0.05, 0.05, 0.72], material: table_wood}
  - {name: table_leg_c, centre: [1.95, -1.15, 0.36], size: [0.05, 0.05, 0.72], material: table_wood}
  - {name: table_leg_d, centre: [3.25, -1.15, 0.36], size: [0.05, 0.05, 0.72], material: table_wood}
  - {name: sideboard, centre: [-2.78, -1.0, 0.32], size: [0.42, 1.5, 0.64], material: oak, faces: {top: teak}}
  - {name: tv, centre: [-2.96, -1.0, 1.10], size: [0.05, 1.1, 0.64], material: tv_frame, faces: {front: tv_screen}}
  - {name: ottoman, centre: [-1.2, 1.6, 0.22], size: [0.6, 0.6, 0.44], yaw_deg: 25, material: cushion}
  - {name: skirting_front, centre: [4.99, 0, 0.04], size: [0.02, 6, 0.08], material: trim}
  - {name: skirting_back, centre: [-2.99, 0, 0.04], size: [0.02, 6, 0.08], material: trim}
  - {name: skirting_left, centre: [1, 2.99, 0.04], size: [8, 0.02, 0.08], material: trim}
  - {name: skirting_right, centre: [1, -2.99, 0.04], size: [8, 0.02, 0.08], material: trim}
  - {name: ceiling_lamp, centre: [1.0, 0.0, 2.77], size: [0.5, 0.5, 0.06], material: lamp}
