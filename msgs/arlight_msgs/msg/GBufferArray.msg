# Several G-buffers of one instant: the auxiliary orthographic buffers of fusion/aux_gbuffers
# (left, right, top and the light view), each with its own Projection. header.frame_id is the world
# frame; header.stamp the depth frame they belong to.
std_msgs/Header header
GBuffer[] buffers
