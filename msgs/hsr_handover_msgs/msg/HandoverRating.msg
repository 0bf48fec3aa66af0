# An operator's rating of a hand-over (`handover rate`), on /handover/ratings: dmp_executor
# puts it into that goal's HandoverEpisode.

std_msgs/Header header

# The goal rated (its UUID in hex); empty: the goal running, or else the last one that ended.
string goal_id

# HandoverEpisode.RATING_WORST (1) to RATING_BEST (5).
uint8 rating
