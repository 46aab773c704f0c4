"""The world around the transfer: bed, mattress, chair, floor, the person's and the robot's
volumes, the declared contacts, and distances between them (coal exact; CasADi smooth)."""
