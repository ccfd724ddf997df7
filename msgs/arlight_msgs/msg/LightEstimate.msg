# The estimated real-world lighting (paper Section 5.2): distant white light as spherical
# harmonics l(z), plus the readouts robot perception and AR renderers need.
# header.frame_id: the frame the SH and dominant_direction are expressed in (the world frame);
# header.stamp: the stamp of the camera frame the estimate was made from.
std_msgs/Header header

# Number of SH bands (4 = degrees 0..3 = 16 coefficients).
uint8 sh_bands

# Monochrome SH of incident radiance, sh_bands^2 coefficients. Real, orthonormal SH (the integral
# of Y_lm^2 over the sphere is 1), ordered (l,m) = (0,0),(1,-1),(1,0),(1,1),(2,-2),...,(3,3),
# without the Condon-Shortley phase: Y_1,-1 = 0.488603*y, Y_1,0 = 0.488603*z, Y_1,1 = 0.488603*x.
float32[] sh_coefficients

# The same light per color channel in ARCore's ambient spherical-harmonics layout: bands 0..2
# (9 coefficients), interleaved r,g,b per coefficient, ordered as above, in ARCore's basis, which
# has the Condon-Shortley phase: coefficients 1, 3, 5, 7 (m = -1, +1) are -1 times those of the
# basis above. Shaded as ARCore's samples do (each coefficient times sphericalHarmonicFactors,
# then the basis 1, y, z, x, xy, yz, 3z^2-1, xz, x^2-y^2) it gives E(n)/pi, the radiance of an
# albedo-1 diffuse surface with normal n in header.frame_id (rotate n from your renderer's frame).
float32[27] ambient_sh_rgb

# Unit vector toward the dominant light, in header.frame_id (the world frame).
geometry_msgs/Vector3 dominant_direction
# The same direction in the camera optical frame of this estimate's image.
string camera_frame_id
geometry_msgs/Vector3 dominant_direction_camera

# Radiance of the dominant light along dominant_direction (renderer units: linear, as the image).
float32 intensity
# The same fitted to linear r, g, b separately: the dominant light's colour and strength.
float32[3] intensity_rgb
# The light without the dominant light (sky and ground hemispheres of the directional + ambient
# fit), sh_bands^2 coefficients in the basis above, header.frame_id: add it beside a dominant
# light that you shade and shadow yourself, as ARCore's main light and ambient SH.
float32[] ambient_sh_coefficients
# RMS residual of the least-squares fit T*l = Ic, in linear intensity units.
float32 residual
# 0 = do not use, 1 = fully trusted; from residual, sample count and conditioning.
float32 confidence
# Whether to use the estimate at all, read before confidence:
uint8 NOT_YET = 0        # no usable estimate for this frame (no fit, or fewer than min_samples samples); confidence 0
uint8 VALID = 1          # the fit holds (confidence > 0) and fusion tracked the camera
uint8 LOST_TRACKING = 2  # fusion reported this frame LOST: the world-frame light sits under the last pose kept
uint8 validity
# Number of pixels (rows of T) the fit used.
uint32 sample_count
