# A voxel grid in world (RAS, mm) coordinates: world = origin + direction * diag(spacing) * ijk.
uint32[3] dims
float64[3] spacing       # mm
float64[3] origin        # mm, RAS, of voxel (0, 0, 0)
float64[9] direction     # row-major 3x3; column k is voxel axis k in RAS
