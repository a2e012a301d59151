# One kept configuration of the FE closure (frame 0 is the open state).
CaseHeader header
uint32 index
uint32 count
float64 time_s           # simulated time
TriangleMesh mesh        # cell arrays deformation_gradient, green_lagrange, areal_stretch; point array displacement
