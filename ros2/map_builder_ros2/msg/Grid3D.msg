# The exact dense 3D grid: data[i + NX*(j + NY*k)] is 1 for an occupied cell, 0 for a free one.
# ROS 2 copy of the ROS 1 msg/Grid3D.msg, the same fields in the same order. Adapted:
# - "Header header" becomes std_msgs/Header (ROS 2 names the package; its Header has no seq).
std_msgs/Header header
GridSpec spec
uint8[] data
