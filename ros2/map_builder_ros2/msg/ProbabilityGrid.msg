# Obstacle probabilities from the archive, reused for a matching grid (SPEC section 6).
# ROS 2 copy of the ROS 1 msg/ProbabilityGrid.msg, the same fields in the same order. Adapted:
# - "Header header" becomes std_msgs/Header (ROS 2 names the package; its Header has no seq).
# - "time archived" becomes builtin_interfaces/Time (ROS 2 has no time primitive; sec is int32
#   and nanosec uint32 where ROS 1 has uint32 secs and nsecs).
std_msgs/Header header
GridSpec spec
string model_name
# The time stored in the archive header (local time of the map_output call).
builtin_interfaces/Time archived
string source_file
# One value in [0, 1] per cell, in GridSpec order.
float32[] probability
