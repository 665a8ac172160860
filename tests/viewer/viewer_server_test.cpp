// The viewer's server on 127.0.0.1 (a port the system picks): real requests over a socket, then a
// bounded fuzz-style run of malformed ones. Every answer must be a well-formed HTTP status in the
// expected set, and the server must still serve the page afterwards.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include "pointvis/io.h"
#include "pointvis/viewer.h"
#include "test_support.h"
#include "viewer_scenes.h"

namespace pointvis {
namespace {

constexpr double kReadTimeoutS = 0.25;

/// Sends `request` as is to 127.0.0.1:port, then reads until the server closes or 3 s pass.
/// Returns the status code of the answer's first line, 0 when there was none.
int http_exchange(int port, const std::string& request, std::string* answer = nullptr) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;  // the server may close early on an oversized request
    sent += static_cast<std::size_t>(n);
  }
  // No shutdown(SHUT_WR): cpp-httplib answers nothing on a half-closed connection. A request the
  // server cannot finish reading is cut off by its read timeout (kReadTimeoutS), then it closes.
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  char buf[65536];
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 200) <= 0) continue;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    // A whole answer (headers and Content-Length bytes) is enough: a request whose
    // "Connection: close" was mangled leaves the connection open for the next one.
    const auto head_end = text.find("\r\n\r\n");
    if (head_end == std::string::npos) continue;
    const auto length_at = text.find("Content-Length: ");
    const std::size_t length = length_at < head_end ? std::stoul(text.substr(length_at + 16, 20)) : 0;
    if (text.size() >= head_end + 4 + length) break;
  }
  ::close(fd);
  if (answer) *answer = text;
  if (text.rfind("HTTP/1.1 ", 0) != 0 || text.size() < 12) return 0;
  return std::stoi(text.substr(9, 3));
}

std::string get_request(int port, const std::string& path, const std::string& host = "") {
  return "GET " + path + " HTTP/1.1\r\nHost: " + (host.empty() ? "127.0.0.1:" + std::to_string(port) : host) +
         "\r\nConnection: close\r\n\r\n";
}

std::string post_request(int port, const std::string& path, const std::string& body) {
  return "POST " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
         "\r\nContent-Type: application/json\r\nConnection: close\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\n\r\n" + body;
}

struct RunningServer {
  ViewerScene scene;
  std::unique_ptr<ViewerServer> server;
  std::thread thread;
  explicit RunningServer(ViewerScene s) : scene(std::move(s)) {
    ViewerServerSettings settings;
    settings.read_timeout_s = kReadTimeoutS;
    server = std::make_unique<ViewerServer>(scene, settings);
    thread = std::thread([this] { server->run(); });
  }
  ~RunningServer() {
    server->stop();
    thread.join();
  }
};

ViewerScene sphere_wall_scene() {
  const test::SphereWall s = test::sphere_in_front_of_wall();
  ViewerSources sources;
  sources.first_level_points = 4096;
  return make_viewer_scene(s.cloud, {{"c", s.camera, {}}}, {}, {}, sources);
}

TEST(ViewerServer, ServesThePageAndAnswersLiveVisibilityOnLoopback) {
  RunningServer running(sphere_wall_scene());
  const int port = running.server->port();
  ASSERT_GT(port, 0);
  EXPECT_EQ(running.server->url(), "http://127.0.0.1:" + std::to_string(port) + "/");
  std::string answer;
  EXPECT_EQ(http_exchange(port, get_request(port, "/"), &answer), 200);
  EXPECT_NE(answer.find("viewer.js"), std::string::npos);
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/scene")), 200);
  const test::SphereWall s = test::sphere_in_front_of_wall();
  EXPECT_EQ(http_exchange(port, post_request(port, "/api/visibility", camera_to_json(s.camera)), &answer), 200);
  EXPECT_NE(answer.find("X-Pointvis-Ms: "), std::string::npos);
  // Another site's page that resolves its own name to this address gets nothing.
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/scene", "attacker.example:" + std::to_string(port))), 403);
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/scene", "localhost:" + std::to_string(port))), 200);
}

TEST(ViewerServer, AnswersWhileTheSceneIsReadAndPreparedInSteps) {
  ViewerSceneSlot slot;
  ViewerServerSettings settings;
  settings.read_timeout_s = kReadTimeoutS;
  ViewerServer server(slot, settings);
  std::thread serving([&] { server.run(); });
  const int port = server.port();
  std::string answer;
  // Before anything is read the page is served and the scene says so.
  EXPECT_EQ(http_exchange(port, get_request(port, "/")), 200);
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/scene"), &answer), 200);
  EXPECT_NE(answer.find("\"stage\":\"reading\""), std::string::npos) << answer;
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/points/0/positions")), 503);

  test::SphereWall s = test::sphere_in_front_of_wall();
  s.cloud.normals.clear();
  const test::TempDir dir;
  ViewerSources sources;
  sources.cloud_path = dir.file("scene.ply");
  sources.first_level_points = 4096;
  write_ply(sources.cloud_path, s.cloud);
  load_viewer_scene_in_steps(sources, slot);
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/scene"), &answer), 200);
  EXPECT_NE(answer.find("\"stage\":\"complete\""), std::string::npos);
  EXPECT_EQ(http_exchange(port, post_request(port, "/api/visibility", camera_to_json(s.camera))), 200);
  // The stepwise scene is load_viewer_scene's.
  const ViewerScene whole = load_viewer_scene(sources);
  EXPECT_EQ(slot.scene()->order, whole.order);
  EXPECT_EQ(slot.scene()->normals.size(), whole.normals.size());
  EXPECT_GT(slot.scene()->ms_prepared, 0.0);
  server.stop();
  serving.join();
}

TEST(ViewerServer, FuzzedRequestsGetClientErrorsAndNeverStopTheServer) {
  RunningServer running(sphere_wall_scene());
  const int port = running.server->port();
  const std::string host = "Host: 127.0.0.1:" + std::to_string(port) + "\r\n";
  const test::SphereWall s = test::sphere_in_front_of_wall();
  const std::string camera = camera_to_json(s.camera);
  std::mt19937 rng(15);
  auto random_bytes = [&](std::size_t n) {
    std::string b(n, '\0');
    for (char& c : b) c = static_cast<char>(rng() & 0xFF);
    return b;
  };
  const std::vector<std::string> paths{"/", "/api/scene", "/api/points/0/positions", "/api/visibility",
                                       "/api/cameras/0/mask", "/api/points/0/normals", "/viewer.js", "/api/scalars/0"};
  // Fixed shapes first, then random mutations of valid requests; bounded in count.
  std::vector<std::string> requests{
      "", "\r\n\r\n", "GET\r\n\r\n", "GET / HTTP/9.9\r\n\r\n", "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n" + host + "\r\n",
      "GET / HTTP/1.1\r\n" + host + "X-Long: " + std::string(20000, 'b') + "\r\n\r\n",
      "POST /api/visibility HTTP/1.1\r\n" + host + "Content-Length: 99999999999\r\n\r\n{}",
      "POST /api/visibility HTTP/1.1\r\n" + host + "Content-Length: -5\r\n\r\n",
      "POST /api/visibility HTTP/1.1\r\n" + host + "Content-Length: 10\r\n\r\n{\"wid",
      "POST /api/visibility HTTP/1.1\r\n" + host + "Transfer-Encoding: chunked\r\n\r\nzz\r\n",
      "POST /api/visibility HTTP/1.1\r\n" + host + "Content-Length: 200000\r\n\r\n" + std::string(200000, '{'),
      "BREW /api/scene HTTP/1.1\r\n" + host + "\r\n", "GET /../../../../etc/passwd HTTP/1.1\r\n" + host + "\r\n",
      "GET /api/points/0/positions?x=../../etc/passwd HTTP/1.1\r\n" + host + "\r\n",
      "GET %00 HTTP/1.1\r\n" + host + "\r\n", random_bytes(3000)};
  for (int i = 0; i < 80; ++i) {
    std::string r = i % 2 ? post_request(port, "/api/visibility", camera) : get_request(port, paths[rng() % paths.size()]);
    const std::size_t edits = 1 + rng() % 4;
    for (std::size_t e = 0; e < edits && !r.empty(); ++e) {
      const std::size_t at = rng() % r.size();
      switch (rng() % 4) {
        case 0: r[at] = static_cast<char>(rng() & 0xFF); break;
        case 1: r.erase(at, 1 + rng() % 8); break;
        case 2: r.insert(at, random_bytes(1 + rng() % 16)); break;
        default: r.resize(at); break;  // truncated
      }
    }
    requests.push_back(std::move(r));
  }
  const std::set<int> allowed{0, 200, 400, 403, 404, 405, 413, 414, 431, 500};
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t answered = 0;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    std::string answer;
    const int status = http_exchange(port, requests[i], &answer);
    EXPECT_TRUE(allowed.count(status)) << "request " << i << " got " << status << ": " << answer.substr(0, 200);
    // A 500 is the server's own fault, never a malformed request's.
    EXPECT_NE(status, 500) << "request " << i << ": " << answer.substr(0, 300);
    answered += status != 0;
    // The fuzzing is bounded in time as well as in count.
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(60)) break;
  }
  EXPECT_GT(answered, requests.size() / 2);
  EXPECT_EQ(http_exchange(port, get_request(port, "/api/scene")), 200);
  EXPECT_EQ(http_exchange(port, post_request(port, "/api/visibility", camera)), 200);
}

TEST(ViewerServer, StopBeforeOrJustAfterRunNeverHangs) {
  // cpp-httplib ignores a stop() that comes before its loop starts; a server stopped at once (as
  // a test that finishes quickly does) must still end.
  const ViewerScene scene = sphere_wall_scene();
  {
    ViewerServer server(scene, {});
    server.stop();
    server.run();  // returns at once
  }
  for (int i = 0; i < 20; ++i) RunningServer running(scene);  // run() in a thread, stopped at once
}

TEST(ViewerServer, RefusesAPortInUseAndKnowsLoopbackNames) {
  RunningServer running(sphere_wall_scene());
  ViewerServerSettings same;
  same.port = running.server->port();
  EXPECT_THROW(ViewerServer(running.scene, same), Error);
  ViewerServerSettings bad;
  bad.port = 70000;
  EXPECT_THROW(ViewerServer(running.scene, bad), Error);
  for (const char* h : {"127.0.0.1", "127.1.2.3", "localhost", "::1"}) EXPECT_TRUE(is_loopback_host(h)) << h;
  for (const char* h : {"0.0.0.0", "192.168.1.2", "127.0.0.1.example.com", "::", "example.com"})
    EXPECT_FALSE(is_loopback_host(h)) << h;
}

// The socket loop is a module loaded from beside the program (src/viewer/http_backend.h); a
// program copied away from it must say which file it looked for, not crash or hang.
TEST(ViewerServer, AProgramWithoutItsHttpModuleSaysWhichFileItMisses) {
  const test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "bin");
  const std::string program = (dir.path() / "bin" / "pointvis").string();
  std::filesystem::copy_file(test::cli_path(), program);
  const std::string cloud = dir.file("cloud.xyz");
  test::write_text(cloud, "0 0 0\n1 0 0\n0 1 0\n");
  std::string output;
  const int status = test::run_command(test::shell_quote(program) + " view " + test::shell_quote(cloud) + " --port 0", &output);
  EXPECT_EQ(status, 1) << output;
  EXPECT_NE(output.find("cannot load the viewer's HTTP module"), std::string::npos) << output;
  EXPECT_NE(output.find((dir.path() / "bin" / "../lib").string()), std::string::npos) << output;
  // The commands that serve nothing run as before.
  EXPECT_EQ(test::run_command(test::shell_quote(program) + " --version", &output), 0) << output;
}

}  // namespace
}  // namespace pointvis
