<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS settings of the test suite (test/conftest.py points FASTRTPS_DEFAULT_PROFILES_FILE
  here unless it is set).

  Discovery data between participants of one process goes through the transport, not
  Fast DDS's intra-process delivery (user data still does). The tests run several
  participants in one process (the node under test, its clients, one rclpy context each).
  With discovery delivered intra-process, the thread that destroys an endpoint delivers
  the "endpoint removed" announcement to the other participants' discovery listeners
  itself, while holding its own discovery writer's lock, and then waits for the receiving
  participant's PDP lock. Meanwhile that participant's event thread holds its PDP lock
  while it removes a participant whose lease expired, and waits for the writer lock.
  That lock-order inversion in Fast DDS 2.14 (the wheels' libfastrtps.so.2.14) hung one
  pytest worker for good in CI. The worker's main thread was destroying an action client
  (rcl_action_client_fini, EDPSimple::removeLocalReader,
  StatefulWriter::deliver_sample_to_intraprocesses,
  EDPSimpleSUBListener::onNewCacheChangeAdded, PDP::removeReaderProxyData). Its dds.ev
  thread was in PDP::check_remote_participant_liveliness, EDPSimple::removeRemoteEndpoints
  and StatefulWriter::matched_reader_remove.

  USER_DATA_ONLY: "Discovery metadata keeps using ordinary transport" (Fast DDS
  documentation, Intra-process delivery; XML element library_settings).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <library_settings>
    <intraprocess_delivery>USER_DATA_ONLY</intraprocess_delivery>
  </library_settings>
</dds>
