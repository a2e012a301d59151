# How a pipeline step went. When ok is false the message's other fields are empty and
# later steps are skipped; the report lists the error.
string step              # direct_registration, medial, annulus, fe, tracking, strain, evaluation, truth
bool ok
string error
float64 duration_s
ConvergenceSeries[] convergence   # the step's convergence curves, in the order first reported
