#pragma once
// The shipped designs as `td3sim estimate` options: the default, the literal reading of the
// paper, and the calibrated U50 designs of Tables III-IV with their agents; and the four robots.
namespace td3sim::testing_support {

inline const char* const kShippedDesigns[] = {
    "",
    "--hw literal",
    "--hw u50/td3_ori --variant td3_ori",
    "--hw u50/ts1 --variant ts1",
    "--hw u50/bfp24 --variant bfp24",
    "--hw u50/bfp12 --variant bfp12",
    "--hw u50/td3lite --variant bfp12_ts1",
};
inline const char* const kRobots[] = {"hopper", "half_cheetah", "walker2d", "ant"};

}  // namespace td3sim::testing_support
