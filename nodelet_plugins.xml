<library path="lib/libtrinocular_nbv_nodelets">
  <class name="trinocular_nbv/simulator" type="trinocular_nbv::SimulatorNodelet" base_class_type="nodelet::Nodelet">
    <description>
      Simulated robot with a pan-tilt head and the active trinocular sensor in a world file: head commands
      (std_msgs/Float64) in; stereo images with camera_info, projector_info, joint_states, odom tf, the
      true pose and optionally /clock out.
    </description>
  </class>
  <class name="trinocular_nbv/stripe_triangulation" type="trinocular_nbv::StripeTriangulationNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Synchronized left/right images, camera_info and projector_info in; sub-pixel stripe peaks, the
      trinocular test and triangulation give a PointCloud2 (x, y, z, intensity, stripe) in the left optical frame.
    </description>
  </class>
  <class name="trinocular_nbv/cloud_filter" type="trinocular_nbv::CloudFilterNodelet" base_class_type="nodelet::Nodelet">
    <description>
      A PointCloud2 in; transformed by tf2 into the target frame, cut to a height band, voxelized and
      cleared of radius outliers (each step optional); the filtered PointCloud2 out.
    </description>
  </class>
</library>
