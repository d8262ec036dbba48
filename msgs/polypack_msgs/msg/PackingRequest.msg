# A request to build one packing.

# Client-chosen identifier of the run, echoed in every reply.
string request_id
# Deposition protocol: "random" or "potential".
string protocol
# Size span s = (d_max - d_min) / (d_max + d_min), in [0, 1).
float64 span
# Shape parameter a of the particle size distribution.
float64 a
# Shape parameter b of the particle size distribution.
float64 b
# Number of size classes.
uint32 classes
# Spacing of the class diameters: "linear" or "geometric".
string spacing
# Minimum number of discs of every class.
uint64 per_class_min
# Minimum total number of discs.
uint64 n_min
# Maximum total number of discs.
uint64 n_max
# Box width in units of d_max.
float64 width
# Seed of the random generator.
uint64 seed
# Discs per streamed batch; 0 = node default.
uint32 batch_size
# Longest time between two streamed batches, ms; 0 = node default.
uint32 batch_period_ms
