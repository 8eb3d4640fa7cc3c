# The eight SetGrid values (SPEC section 1): cell (i,j,k) is the closed box
# [ox+i*g, ox+(i+1)*g] x [oy+j*g, oy+(j+1)*g] x [oz+(k-LO)*g, oz+(k-LO+1)*g], metres, map frame.
# ROS 2 copy of the ROS 1 msg/GridSpec.msg: the same fields in the same order, unchanged.
float64 origin_x
float64 origin_y
float64 origin_z
float64 grid_size
int16 grid_number_x
int16 grid_number_y
int16 grid_number_z_hi
int16 grid_number_z_lo
