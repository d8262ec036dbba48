# A signed length of time.

# Seconds, valid over all int32 values.
int32 sec
# Nanoseconds in [0, 1e9), added to sec.
uint32 nanosec
