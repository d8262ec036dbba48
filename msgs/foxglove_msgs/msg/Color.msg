# A color in RGBA format, each component in [0, 1].
float64 r
float64 g
float64 b
float64 a
