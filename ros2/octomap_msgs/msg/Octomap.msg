# An octree (OctoMap) serialised as bytes, with its frame and stamp.
# ROS 1 writes "Header header"; ROS 2 names the package: std_msgs/Header (which has no seq).
std_msgs/Header header

# true: binary tree (free/occupied only, the .bt stream); false: full tree (.ot stream)
bool binary

# Octree class name, e.g. "OcTree", as octomap::AbstractOcTree::createTree expects it
string id

# Edge of the smallest (leaf) nodes [m]
float64 resolution

# The serialised tree (octomap's writeBinaryData / writeData byte stream)
int8[] data
