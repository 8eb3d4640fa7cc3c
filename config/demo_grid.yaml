# The sample world's grid (models/EnvSampleWithBumpAndObstacle.wrl, an 8 m x 6 m room), built at
# start-up by demo.launch: 5 cm cells, origin_z 2 cm above the floor top so the floor stays out
# of the 2D map while the 3 cm bump shows.
initial_grid: {origin_x: -0.1, origin_y: -0.1, origin_z: 0.02, grid_size: 0.05,
               grid_number_x: 164, grid_number_y: 124, grid_number_z_hi: 24, grid_number_z_lo: 3}
