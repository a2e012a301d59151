# The FE closure of a case: the kept frames and how the solve went.
CaseHeader header
StepOutcome outcome
FeSummary summary
bool has_summary         # false when the solver failed before it could summarise
FeFrame[] frames
