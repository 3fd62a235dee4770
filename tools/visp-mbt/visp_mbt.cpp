// visp_mbt: ViSP 3.5's model-based tracker (vpMbGenericTracker, moving edges + KLT, as ViSP's
// tutorial-mb-generic-tracker on mbt/cube) run from an initial pose on an image sequence; prints
// CSV frame,tx,ty,tz,tux,tuy,tuz (the pose cMo of each frame as a vpPoseVector: metres, θu rad).
// usage: visp_mbt CONFIG.xml MODEL.cao INIT.pos PATTERN FIRST LAST [--edges-only]
#include <visp3/core/vpConfig.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpIoTools.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/mbt/vpMbGenericTracker.h>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>

int main(int argc, char **argv) {
  if (argc < 7) {
    std::cerr << "usage: visp_mbt CONFIG.xml MODEL.cao INIT.pos PATTERN FIRST LAST [--edges-only]\n";
    return 2;
  }
  bool edges_only = argc > 7 && std::strcmp(argv[7], "--edges-only") == 0;
  int first = std::atoi(argv[5]), last = std::atoi(argv[6]);
  std::ifstream pos(argv[3]);
  double p[6];
  for (double &x : p)
    if (!(pos >> x)) {
      std::cerr << argv[3] << ": needs 6 numbers tx ty tz tux tuy tuz\n";
      return 2;
    }
  vpHomogeneousMatrix cMo(vpPoseVector(p[0], p[1], p[2], p[3], p[4], p[5]));
  int type = edges_only ? vpMbGenericTracker::EDGE_TRACKER
                        : (vpMbGenericTracker::EDGE_TRACKER | vpMbGenericTracker::KLT_TRACKER);
  vpMbGenericTracker tracker(1, type);
  tracker.loadConfigFile(argv[1]);
  tracker.loadModel(argv[2]);
  tracker.setDisplayFeatures(false);
  vpImage<unsigned char> I;
  char name[4096];
  std::printf("frame,tx,ty,tz,tux,tuy,tuz\n");
  for (int k = first; k <= last; ++k) {
    std::snprintf(name, sizeof name, argv[4], k);
    vpImageIo::read(I, name);
    if (k == first) {
      tracker.initFromPose(I, cMo);
    } else {
      tracker.track(I);
    }
    tracker.getPose(cMo);
    vpPoseVector v(cMo);
    std::printf("%d,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f\n", k - first, v[0], v[1], v[2], v[3], v[4], v[5]);
  }
  return 0;
}
