# u of phi(x) = x + u(x) on a grid (mm, RAS): Greedy's warp convention.
string name              # direct_warp, direct_warp_inv, ...
VolumeGeometry geometry
float64[] data           # ux, uy, uz per voxel, x fastest
