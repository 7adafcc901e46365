<library path="lib/libtrinocular_nbv_test_nodelets">
  <class name="trinocular_nbv_test/zero_copy_probe" type="trinocular_nbv_test::ZeroCopyProbeNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Test only: reports the address of every image, camera_info and cloud it receives.</description>
  </class>
  <class name="trinocular_nbv_test/throwing_probe" type="trinocular_nbv_test::ThrowingProbeNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Test only: throws from its callback on request, behind the package's CallbackGuard.</description>
  </class>
</library>
