#!/usr/bin/python3
"""Fails when a file of the ROS-free core includes a header of a catkin package.

The core (include/ardrone_nav/core/, src/core/) must build with Eigen, OpenCV, ViSP and libav* only. Forbidden:
any header under a directory named after a catkin package installed on this machine (Debian installs each
package.xml as /usr/share/<name>/package.xml), the usual ROS header families even when not installed (ros/,
*_msgs/, tf2*, pluginlib, nodelet, ...), and this package's generated messages (ardrone_nav/<Msg>.h: anything
under ardrone_nav/ that is not ardrone_nav/core/).

It checks itself first on a small tree with known violations, so a checker that matches nothing fails too.
"""
import argparse
import glob
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ElementTree

INCLUDE_RE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.MULTILINE)
ALWAYS_FORBIDDEN = re.compile(
    r'^(ros|roscpp|rosbag|nodelet|pluginlib|class_loader|tf|tf2[a-z_]*|image_transport|cv_bridge|'
    r'camera_info_manager|dynamic_reconfigure|diagnostic_updater|actionlib|[a-z0-9_]+_msgs|[a-z0-9_]+_srvs)/')
SOURCE_SUFFIXES = ('.h', '.hpp', '.hh', '.cpp', '.cc', '.cxx', '.c', '.ipp', '.tpp')


def installed_catkin_packages():
    names = set()
    for path in glob.glob('/usr/share/*/package.xml'):
        try:
            root = ElementTree.parse(path).getroot()
        except ElementTree.ParseError:
            continue
        name = root.findtext('name')
        export = root.find('export')
        build_type = export.findtext('build_type') if export is not None else None
        # ROS 2-only packages (ament) in Debian are not catkin packages, but their headers are no better in the core.
        if name and build_type in (None, 'catkin', 'ament_cmake', 'cmake'):
            names.add(name.strip())
    return names


def violations(roots, catkin_names):
    found = []
    for root in roots:
        for dirpath, _, files in os.walk(root):
            for fname in sorted(files):
                if not fname.endswith(SOURCE_SUFFIXES):
                    continue
                path = os.path.join(dirpath, fname)
                with open(path, encoding='utf-8', errors='replace') as f:
                    text = f.read()
                for match in INCLUDE_RE.finditer(text):
                    header = match.group(1)
                    line = text.count('\n', 0, match.start()) + 1
                    first = header.split('/', 1)[0]
                    why = None
                    if ALWAYS_FORBIDDEN.match(header):
                        why = 'a ROS header'
                    elif first == 'ardrone_nav' and not header.startswith('ardrone_nav/core/'):
                        why = "this package's ROS layer or generated messages"
                    elif '/' in header and first in catkin_names:
                        why = 'a header of the catkin package %s' % first
                    if why:
                        found.append('%s:%d: includes <%s>: %s' % (path, line, header, why))
    return found


def self_test(catkin_names):
    with tempfile.TemporaryDirectory() as tmp:
        bad = os.path.join(tmp, 'bad.cpp')
        with open(bad, 'w') as f:
            f.write('#include <ros/ros.h>\n#include "sensor_msgs/Image.h"\n#include <ardrone_nav/Navdata.h>\n'
                    '#include <ardrone_nav/core/util/result.h>\n#include <opencv2/core.hpp>\n#include <vector>\n'
                    '  #  include <tf2_ros/buffer.h>\n')
        found = violations([tmp], catkin_names)
        return len(found) == 4, found


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--source-dir', default=os.path.join(os.path.dirname(__file__), '..'))
    args = parser.parse_args()
    catkin_names = installed_catkin_packages()
    ok, found = self_test(catkin_names)
    if not ok:
        print('check_core_ros_free: self-test failed, the checker itself is broken:\n  ' + '\n  '.join(found))
        return 1
    roots = [os.path.join(args.source_dir, 'include', 'ardrone_nav', 'core'), os.path.join(args.source_dir, 'src', 'core')]
    missing = [r for r in roots if not os.path.isdir(r)]
    if missing:
        print('check_core_ros_free: missing core directories: %s' % ', '.join(missing))
        return 1
    found = violations(roots, catkin_names)
    if found:
        print('The ROS-free core includes ROS headers:\n  ' + '\n  '.join(found))
        return 1
    count = sum(len([f for f in fs if f.endswith(SOURCE_SUFFIXES)]) for r in roots for _, _, fs in os.walk(r))
    print('check_core_ros_free: %d core files, no catkin header (checked against %d installed catkin packages)'
          % (count, len(catkin_names)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
