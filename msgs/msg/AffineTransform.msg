# A 12-degree-of-freedom affine map fixed RAS -> moving RAS (Greedy's .mat convention).
# geometry_msgs/Transform cannot hold shear or scaling, hence the full matrix.
string name              # direct, phi1, phi2, ..., phi3
float64[16] matrix       # row-major 4x4, last row 0 0 0 1
