# Progress of a case step.
CaseHeader header
string stage             # e.g. "FE closure"
float64 fraction         # 0..1, or -1 when unknown
string message
