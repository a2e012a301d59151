# Where a message came from, so a recording can be audited step by step.
string node              # the node (or in-process step) that made the message
string version           # valvetrack version
string parameters_hash   # SHA-256 (hex) of the canonical pipeline parameters of the run
string[] input_hashes    # content hashes of the messages this one was computed from
string content_hash      # SHA-256 (hex) of this message's CDR with an empty header (see libs/msgs)
