# An octree and where it lies in the header's frame.
std_msgs/Header header

# Pose of the tree's origin in header.frame_id
geometry_msgs/Pose origin

# The tree itself
octomap_msgs/Octomap octomap
