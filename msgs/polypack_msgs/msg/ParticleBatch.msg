# Consecutive deposited discs of one packing run, streamed while it is built.

# The run these discs belong to.
string request_id
# Batch number within the run, 0-based, without gaps.
uint64 sequence
# Id of the first disc of this batch (the ids are consecutive).
uint32 first_id
# The discs, in deposition order.
Particle[] particles
