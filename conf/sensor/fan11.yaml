# The paper's sparse depth sensor (Sec. II-A, Fig. 2): 11 rays over a 60 degree vertical fan.
n_rays: 11
fov_deg: 60.0            # Intel RealSense D435 vertical field of view
position: [0.30, 0.0, 0.05]  # m, ray origin in the base frame (front of the base, h ~ 0.5 m standing)
max_distance: 20.0       # m, rays that meet nothing closer report +inf
