# Commonsense prior for a goal: how likely the goal is near each object (kind = object)
# or inside each room (kind = room). These are the values of IsCooccur in the PSL rules.
string KIND_OBJECT=object
string KIND_ROOM=room

std_msgs/Header header
# Goal object name as the user typed it, e.g. "toilet".
string goal
# KIND_OBJECT or KIND_ROOM.
string kind
# Candidate labels and their scores, same length; scores linearly normalised into [0, 1].
string[] labels
float32[] scores
# Backend ("embedding", "deberta", "chat", "table", ...), model id and prompt version.
string backend
string model
string prompt_version
