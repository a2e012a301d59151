# The report of a case: the headline numbers, and report.json in full.
CaseHeader header
string group
string modality
bool complete            # every step ran (errors is empty)
float64 msd_direct_mm    # NaN when not evaluated
float64 msd_proposed_mm
float64 dice_direct
float64 dice_proposed
string[] errors          # "step: message"
string out_dir           # where the worker wrote the case's files
string report_json       # report.json (DESIGN section 7)
