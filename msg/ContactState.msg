# The latched tool-tissue contact state of one PSM held at a SyncedFrame's reference stamp.
string arm                            # PSM1 | PSM2 | PSM3
time stamp                            # the contact event's stamp (the latest at or before the reference)
bool in_contact
