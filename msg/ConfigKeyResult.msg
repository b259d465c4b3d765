# How the AT*CONFIG handshake of one configuration key ended (CONFIG -> ACK bit -> AT*CTRL=5 -> bit cleared).
uint8 PENDING=0         # not finished yet
uint8 ACKNOWLEDGED=1    # the drone read the key (bit 6 set, then cleared)
uint8 NO_ACK=2          # no ACK after every attempt: the drone ignored the key (wrong CONFIG_IDS? paired?)
uint8 ACK_NOT_CLEARED=3 # read, but AT*CTRL=5 did not clear the bit

string key              # e.g. control:euler_angle_max
string value            # as sent
uint8 outcome
string outcome_name     # pending, acknowledged, no_ack, ack_not_cleared
uint8 attempts          # CONFIG sends
float64 round_trip      # s, CONFIG -> ACK of the first attempt (-1: none measured)
