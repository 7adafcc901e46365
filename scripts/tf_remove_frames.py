#!/usr/bin/python3
"""Relays tf_in (a bag's /tf, played as /tf_recorded) to /tf without the transforms to the child frames in
~remove_child_frames (default [odom]). On playback the pipeline's localization broadcasts map -> odom again;
the recorded one would be a second authority for it, and its equal stamps make tf2 drop one as repeated data."""
import rospy
from tf2_msgs.msg import TFMessage


def main():
    rospy.init_node('tf_remove_frames')
    removed = {frame.lstrip('/') for frame in rospy.get_param('~remove_child_frames', ['odom'])}
    pub = rospy.Publisher('/tf', TFMessage, queue_size=100)

    def relay(msg):
        kept = [t for t in msg.transforms if t.child_frame_id.lstrip('/') not in removed]
        if kept:
            pub.publish(TFMessage(transforms=kept))

    rospy.Subscriber('tf_in', TFMessage, relay, queue_size=100, tcp_nodelay=True)
    rospy.loginfo('relaying tf_in to /tf without the child frames %s', sorted(removed))
    rospy.spin()


if __name__ == '__main__':
    main()
