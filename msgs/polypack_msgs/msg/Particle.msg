# One deposited disc. Lengths are in units of the largest diameter d_max.

# support_a / support_b value: the disc rests on the floor y = 0.
int64 SUPPORT_FLOOR=-1
# support_b value when the disc rests on a single support.
int64 SUPPORT_NONE=-2

# Index in deposition order (0-based).
uint32 id
# Centre abscissa in [0, width).
float64 x
# Centre height above the floor.
float64 y
# Diameter.
float64 diameter
# First support: a disc id >= 0, SUPPORT_FLOOR or SUPPORT_NONE.
int64 support_a
# Second support: a disc id >= 0, SUPPORT_FLOOR or SUPPORT_NONE.
int64 support_b
