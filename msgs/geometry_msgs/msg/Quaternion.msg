# An orientation in free space in quaternion form.
float64 x
float64 y
float64 z
float64 w
