# Descriptors of a finished packing, measured in the window window_y0 <= y <= window_y1.

# The run measured.
string request_id
# Bottom of the measurement window (units of d_max).
float64 window_y0
# Top of the measurement window (units of d_max).
float64 window_y1
# Solid fraction: disc area inside the window over the window area.
float64 solid_fraction
# Mean number of contacts per disc z.
float64 coordination
# Fabric anisotropy a_c = 2 (F1 - F2) of the contact normals over [0, pi).
float64 anisotropy
# Half-interval anisotropy (angles in [0, pi/2) doubled, same formula).
float64 anisotropy_half
# Bond order psi_4 = |<exp(4 i theta)>| over contacts.
float64 psi4
# Bond order psi_6 = |<exp(6 i theta)>| over contacts.
float64 psi6
# Mean centre distance of contact pairs over the number-mean diameter (l / mean d).
float64 contact_distance_ratio
# Number of contacts in the window.
uint64 n_contacts
# Coefficient of uniformity C_u = d_60 / d_10 of the analytic distribution.
float64 c_u_analytic
# Coefficient of uniformity C_u of the drawn sample.
float64 c_u_sample
# Number of discs in the packing (N_p).
uint64 n_particles
# Coordination values k of the histogram p_k.
uint32[] p_k_k
# Fraction of discs with k contacts.
float64[] p_k
# Centres of the contact-angle bins, degrees.
float64[] p_theta_deg
# Fraction of contact normals in each angle bin.
float64[] p_theta
