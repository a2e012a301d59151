# The header of every valvetrack case message.
std_msgs/Header header   # stamp: when it was made; frame_id: "ras" (world coordinates in mm, RAS+)
string case_id
string run_id
Provenance provenance
