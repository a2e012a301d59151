# Asks the coordinator to process a case (published on /valvetrack/case_requests).
std_msgs/Header header
string request_id        # chosen by the requester; the result's case report carries it as run_id
string case_path         # case directory or case.yaml, on the workers' file system
string out_dir           # where the case's files go, on the workers' file system
string parameters_json   # pipeline parameters (JSON); empty for the defaults
