<class_libraries>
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
<library path="lib/libtrinocular_nbv_view_acquisition">
  <class name="trinocular_nbv/view_acquisition" type="trinocular_nbv::ViewAcquisitionNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      The AcquireView action: at a standstill, sweeps the head through pan angles (Float64 joint commands,
      joint_states), collects a filtered cloud at each with its tf and publishes one LocalMap in the odom frame.
    </description>
  </class>
</library>
<library path="lib/libtrinocular_nbv_localization">
  <class name="trinocular_nbv/localization" type="trinocular_nbv::LocalizationNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Registers each LocalMap against the global map (nav_msgs/OccupancyGrid) with MRPT ICP from odometry;
      publishes map -> odom, the pose with covariance and a RegistrationReport; rejects untrusted registrations.
    </description>
  </class>
</library>
<library path="lib/libtrinocular_nbv_mapping">
  <class name="trinocular_nbv/mapping" type="trinocular_nbv::MappingNodelet" base_class_type="nodelet::Nodelet">
    <description>
      Inserts every accepted LocalMap into an MRPT occupancy grid (unseen / empty / occupied) and an OctoMap;
      publishes map, map_metadata, map_updates, the occlusion boundary and the voxels; static_map, save and reset.
    </description>
  </class>
</library>
<library path="lib/libtrinocular_nbv_planner">
  <class name="trinocular_nbv/planner" type="trinocular_nbv::PlannerNodelet" base_class_type="nodelet::Nodelet">
    <description>
      The next-view planner: from map (and map_updates), the robot pose in tf and a target, plans on ~plan;
      publishes ~goal, ~pan_command, ~candidates (ViewCandidateArray), ~markers and ~status.
    </description>
  </class>
</library>
<library path="lib/libtrinocular_nbv_navigation">
  <class name="trinocular_nbv/navigation" type="trinocular_nbv::NavigationNodelet" base_class_type="nodelet::Nodelet">
    <description>
      A move_base-compatible MoveBaseAction server: plans on map (and map_updates) from the robot pose in tf by
      A* where the footprint fits, publishes ~plan (nav_msgs/Path) and follows it by cmd_vel; aborts when no path
      exists or the base is blocked.
    </description>
  </class>
</library>
<library path="lib/libtrinocular_nbv_exploration">
  <class name="trinocular_nbv/exploration" type="trinocular_nbv::ExplorationNodelet" base_class_type="nodelet::Nodelet">
    <description>
      The exploration executive: the explore action (target mode or full exploration, budgets, return home,
      pause/resume/cancel); views by acquire_view, plans by planner/plan, driving by move_base.
    </description>
  </class>
</library>
</class_libraries>
