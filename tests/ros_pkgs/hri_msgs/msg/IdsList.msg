# ROS4HRI (REP 155): the IDs currently tracked (faces, bodies, voices or persons), e.g. on
# /humans/bodies/tracked.
std_msgs/Header header
string[] ids
