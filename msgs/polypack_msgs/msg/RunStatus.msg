# Progress of one packing run.

uint8 ACCEPTED=0
uint8 QUEUED=1
uint8 RUNNING=2
uint8 DONE=3
uint8 CANCELLED=4
uint8 REJECTED=5
uint8 FAILED=6

# The run this status is about.
string request_id
# One of the constants above.
uint8 state
# Discs deposited so far.
uint64 deposited
# Discs the run will deposit in total.
uint64 total
# Human-readable detail (e.g. why a request was rejected).
string message
