# One piece of a large message (a volume, a field, a tracking result) on "<topic>/chunks".
# A transfer is the CDR of one message cut into count pieces; the reader reassembles it,
# checks total_bytes and sha256, and acknowledges on "<topic>/acks".
string type_name         # e.g. valvetrack_msgs/msg/Volume
string writer            # the writing node's full name
uint64 transfer_id       # unique per writer
uint32 index
uint32 count
uint64 total_bytes
string sha256            # of the whole reassembled CDR (hex)
uint8[] data
