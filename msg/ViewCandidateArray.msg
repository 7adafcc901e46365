# One decision of the next-view planner: every candidate it considered, and the one it chose.

# stamp: the map's stamp; frame_id: the map frame
Header header
# "planned" (a view was chosen), "complete" (no candidate reveals more than ~min_gain_cells), or
# "no candidate" (none could be positioned and reached)
string status
# fuzzy, nearest_frontier or gain_distance
string strategy
# Weights of G1 and G2 in use (from the AHP matrix when one is set)
float64 w1
float64 w2
# Index of the chosen candidate, -1 when none
int32 chosen
ViewCandidate[] candidates
# Wall time of the whole decision, and of its positioning and sensor data prediction [ms]
float64 planning_time_ms
float64 positioning_time_ms
float64 prediction_time_ms
