<library path="lib/libtrinocular_nbv_test_nodelets">
  <class name="trinocular_nbv_test/zero_copy_probe" type="trinocular_nbv_test::ZeroCopyProbeNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Test only: reports the address of every image, camera_info and cloud it receives.</description>
  </class>
  <class name="trinocular_nbv_test/throwing_probe" type="trinocular_nbv_test::ThrowingProbeNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Test only: throws from its callback on request, behind the package's CallbackGuard.</description>
  </class>
  <class name="trinocular_nbv_test/frame_injector" type="trinocular_nbv_test::FrameInjectorNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Test only: republishes the simulator's newest stereo set at a requested rate, freshly stamped.</description>
  </class>
  <class name="trinocular_nbv_test/slow_consumer" type="trinocular_nbv_test::SlowConsumerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Test only: a subscriber of trinocular/points that takes ~delay_s per cloud.</description>
  </class>
</library>
