# How the pixels of a G-buffer map to 3-D: the camera model of a buffer and where its view is.
# Perspective buffers (Gv, Gr) use the sensor's pinhole model; the auxiliary buffers of the volume V
# are orthographic (paper Section 5.1: "additional geometry buffers extracted from V with
# orthographic projection"), so one message describes both and a world point can be tested in any.

uint8 PERSPECTIVE = 0
uint8 ORTHOGRAPHIC = 1
uint8 model

# Buffer size in pixels; every planar array of the G-buffer holds width*height entries, row-major.
uint32 width
uint32 height

# PERSPECTIVE: focal lengths and principal point in pixels, pixel (u,v) at z-depth d is
#   d*((u-cx)/fx, (v-cy)/fy, 1) in the view frame.
# ORTHOGRAPHIC: fx, fy in pixels per metre, (cx, cy) the pixel of the view axis; pixel (u,v) at
#   depth d is ((u-cx)/fx, (v-cy)/fy, d) in the view frame.
float64 fx
float64 fy
float64 cx
float64 cy

# T_world_view: maps points of the buffer's view frame (optical convention, REP 103: x right,
# y down, z forward along the viewing direction) into the world frame named in the header.
geometry_msgs/Pose t_world_view
