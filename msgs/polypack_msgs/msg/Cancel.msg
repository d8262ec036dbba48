# Ask the node to stop a queued or running packing.

# The run to cancel.
string request_id
