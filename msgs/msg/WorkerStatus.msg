# A worker's heartbeat (published on /valvetrack/workers).
uint8 STATE_READY=0
uint8 STATE_BUSY=1
uint8 STATE_STOPPING=2

std_msgs/Header header
string worker            # unique name
string action            # full name of its ProcessCase action, e.g. /vt/w1/process_case
string host
string version
uint32 capacity          # cases it runs at once
string[] active_cases    # case ids it is working on
uint8 state
