// A posture servo over floatsim's lockstep protocol, in C++17 with the standard library only.
//
// Every control tick it commands qdot_j = clamp(kp * (q*_j - q_j), +-v_max), q*_j the middle of
// joint j's range, from the joint encoders floatsim sends (the README's "Lockstep protocol").
// examples/lockstep/posture.py is the same controller in Python; both give the same time series.
//
//   g++ -std=c++17 -O2 -ffp-contract=off -o posture examples/lockstep/posture.cpp
//   floatsim run --controller-exec ./posture --duration 2
//
// floatsim writes compact JSON ("key":value, no spaces), so finding a key is a string search.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

// The numbers of the array after "key":[ in line.
static std::vector<double> array(const std::string &line, const std::string &key) {
  std::vector<double> out;
  size_t at = line.find("\"" + key + "\":[");
  if (at == std::string::npos) return out;
  const char *p = line.c_str() + at + key.size() + 4;
  while (*p != ']') {
    char *end;
    out.push_back(std::strtod(p, &end));
    p = (*end == ',') ? end + 1 : end;
  }
  return out;
}

// The number after "key": in line.
static double number(const std::string &line, const std::string &key) {
  size_t at = line.find("\"" + key + "\":");
  return at == std::string::npos ? 0.0 : std::strtod(line.c_str() + at + key.size() + 3, nullptr);
}

int main() {
  const double kp = 2.0;  // [1/s]
  std::string line;
  if (!std::getline(std::cin, line)) return 1;
  std::vector<double> lower = array(line, "lower"), upper = array(line, "upper"), target;
  for (size_t j = 0; j < lower.size(); ++j) target.push_back((lower[j] + upper[j]) * 0.5);
  const double vmax = number(line, "max_joint_velocity");
  std::printf("{\"images\": false}\n");
  std::fflush(stdout);
  while (std::getline(std::cin, line) && line.find("\"type\":\"tick\"") != std::string::npos) {
    if (line.find("\"image_bytes\":") != std::string::npos)  // only for a client that asked
      std::cin.ignore(static_cast<std::streamsize>(number(line, "image_bytes")));
    std::vector<double> q = array(line, "q");
    std::printf("{\"qdot\": [");
    for (size_t j = 0; j < q.size(); ++j)
      std::printf("%s%.17g", j ? ", " : "", std::max(-vmax, std::min(vmax, kp * (target[j] - q[j]))));
    std::printf("]}\n");
    std::fflush(stdout);
  }
  return 0;
}
