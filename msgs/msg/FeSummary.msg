# How the FE closure went.
bool converged
uint32 steps
uint32 newton_iterations
float64 min_gap_mm       # smallest distance between non-neighbouring parts over the kept frames
uint32 triangles
float64 simulated_time_s
