# Obstacle probabilities from the archive, reused for a matching grid (doc/contract.md section 6).
Header header
GridSpec spec
string model_name
# The time stored in the archive header (local time of the map_output call).
time archived
string source_file
# One value in [0, 1] per cell, in GridSpec order.
float32[] probability
