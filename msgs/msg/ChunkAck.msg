# A reader's confirmation that it reassembled (or rejected) a transfer.
string reader            # the reading node's full name
string writer
uint64 transfer_id
bool ok
string error
