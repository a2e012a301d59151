# One convergence curve of a step: a value the solver reported at each iteration (a
# registration's cost per iteration of a pyramid level, the FE Newton residual, the load
# factor per step, ...). Values measured in wall-clock time are never included.
string stage             # the solver stage that reported it, e.g. "deformable registration"
string name              # what the value is, e.g. "ncc", "residual"
uint64[] iterations      # the solver's own iteration counter for each value
float64[] values
