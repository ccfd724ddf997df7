# A geometry buffer: per-pixel surface of one view, as planar arrays (paper Section 4, Fig. 2c).
# fusion/gbuffer carries Gv = (Dv, Nv, weights) of the volume raycast; filter/gbuffer carries
# Gr = (depth, normals, color, mask) after D', D'', D'''; fusion/aux_gbuffers carries the
# orthographic buffers around the camera frustum.
# header.frame_id: the view's frame (the camera optical frame for Gv/Gr); header.stamp: the stamp
# of the depth image the buffer was made from, so stages can synchronise on exact stamps.
std_msgs/Header header

# Which view this is: "camera", or for auxiliary buffers "left", "right", "top", "light".
string view

Projection projection

# z-depth along the view axis in metres, NaN = no surface (REP 118's float convention). Always set.
float32[] depth

# Unit surface normals in the view frame, interleaved x,y,z per pixel (3*width*height floats;
# NaN where depth is NaN). f32 keeps the illumination stage's cosines exact; an octahedral
# packing would halve the size but costs the consumer a decode per sample.
float32[] normals

# Volume integration weight of each pixel's surface (the paper's extra trust measure for the image
# space filter). Empty when the producer has none (e.g. Gr).
float32[] weights

# Color of each pixel, rgb8 interleaved (3*width*height bytes). Empty when the producer has none
# (Gv); Gr carries Ic so the illumination stage needs no second subscription for the fit.
uint8[] color

# Where each pixel of Gr came from, so downstream stages can treat moving geometry differently.
# Empty when not applicable (Gv, auxiliary buffers).
uint8 MASK_INVALID = 0
uint8 MASK_STATIC = 1
uint8 MASK_DYNAMIC = 2
uint8[] mask
