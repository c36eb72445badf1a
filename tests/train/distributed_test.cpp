// The distributed pieces on 127.0.0.1 inside one process (two ranks as two threads): options and
// environment, the per-rank batch split, collectives, the gradient reducer against the
// single-process gradient, and the join timeout naming the missing rank.
#include "train/distributed.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <torch/torch.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <thread>

#include "core/error.h"

namespace mp::train {
namespace {

std::vector<data::WindowItem> items(int n) {
  std::vector<data::WindowItem> out;
  for (int i = 0; i < n; ++i) out.push_back({i, 0, 0, 10});
  return out;
}

TEST(RankSlice, SplitsFullBatchEvenlyAndTailFirstRanksFirst) {
  const auto full = items(8);
  for (int r = 0; r < 2; ++r) {
    const auto s = rank_slice(full, r, 2);
    ASSERT_EQ(s.size(), 4u);
    EXPECT_EQ(s.front().sequence, 4 * r);
  }
  // Tail of 5 over 3 ranks: 2, 2, 1; concatenated in rank order = the batch.
  const auto tail = items(5);
  std::vector<int> order;
  std::vector<size_t> sizes;
  for (int r = 0; r < 3; ++r) {
    const auto s = rank_slice(tail, r, 3);
    sizes.push_back(s.size());
    for (const auto& item : s) order.push_back(item.sequence);
  }
  EXPECT_EQ(sizes, (std::vector<size_t>{2, 2, 1}));
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
  // Fewer windows than ranks: the last ranks get none.
  EXPECT_EQ(rank_slice(items(1), 1, 2).size(), 0u);
  EXPECT_EQ(rank_slice(items(1), 0, 2).size(), 1u);
}

TEST(BatchGroups, EpochOrderDoesNotDependOnTheSplit) {
  // Every rank cuts the same shuffled epoch: W ranks × B see the windows of one process × W·B.
  const auto one = data::batch_groups(items(11), 4, true, false, 7);
  ASSERT_EQ(one.size(), 3u);
  EXPECT_EQ(one.back().size(), 3u);
  const auto again = data::batch_groups(items(11), 4, true, false, 7);
  for (size_t g = 0; g < one.size(); ++g) {
    for (size_t i = 0; i < one[g].size(); ++i) EXPECT_EQ(one[g][i].sequence, again[g][i].sequence);
  }
  EXPECT_EQ(data::batch_groups(items(11), 4, true, true, 7).size(), 2u);
}

TEST(DistributedOptions, ReadsTorchrunEnvironment) {
  setenv("RANK", "3", 1);
  setenv("WORLD_SIZE", "4", 1);
  setenv("LOCAL_RANK", "1", 1);
  setenv("LOCAL_WORLD_SIZE", "2", 1);
  setenv("MASTER_ADDR", "10.0.0.5", 1);
  setenv("MASTER_PORT", "29511", 1);
  DistributedOptions o;
  o.apply_environment();
  EXPECT_TRUE(o.worker);
  EXPECT_EQ(o.rank, 3);
  EXPECT_EQ(o.world_size, 4);
  EXPECT_EQ(o.local_rank, 1);
  EXPECT_EQ(o.local_world_size, 2);
  EXPECT_EQ(o.master_addr, "10.0.0.5");
  EXPECT_EQ(o.master_port, 29511);
  EXPECT_FALSE(o.agent_store);
  EXPECT_NO_THROW(o.validate());
  setenv("RANK", "x", 1);
  DistributedOptions bad;
  try {
    bad.apply_environment();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("RANK=x: expected a non-negative integer"),
              std::string::npos);
  }
  for (const char* name :
       {"RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT"})
    unsetenv(name);
  DistributedOptions plain;
  plain.apply_environment();
  EXPECT_FALSE(plain.worker);
}

TEST(DistributedOptions, RejectsBadFlagsAndNcclOnCpuBuild) {
  DistributedOptions o;
  o.set_master("192.168.1.2:29400");
  EXPECT_EQ(o.master_addr, "192.168.1.2");
  EXPECT_EQ(o.master_port, 29400);
  EXPECT_THROW(o.set_master("192.168.1.2"), Error);
  EXPECT_THROW(o.set_master("host:99999"), Error);
  DistributedOptions n;
  n.backend = "nccl";
  try {
    n.validate();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("--backend nccl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("use --backend gloo"), std::string::npos) << e.what();
  }
  DistributedOptions nodes;
  nodes.nnodes = 2;
  EXPECT_THROW(nodes.validate(), Error);  // no --master
  nodes.master_port = 29400;
  nodes.node_rank = 2;
  EXPECT_THROW(nodes.validate(), Error);
}

int free_port() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t size = sizeof addr;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &size);
  close(fd);
  return ntohs(addr.sin_port);
}

DistributedOptions rank_options(int rank, int world, int port, double timeout_s = 30) {
  DistributedOptions o;
  o.worker = true;
  o.rank = rank;
  o.world_size = world;
  o.local_rank = rank;
  o.local_world_size = world;
  o.master_port = port;
  o.timeout_s = timeout_s;
  return o;
}

// Runs body(group) on two ranks (threads); rethrows the first failure.
void on_two_ranks(const std::function<void(ProcessGroup&)>& body) {
  const int port = free_port();
  std::exception_ptr failures[2];
  std::vector<std::thread> threads;
  for (int r = 0; r < 2; ++r) {
    threads.emplace_back([&, r] {
      try {
        ProcessGroup group(rank_options(r, 2, port));
        body(group);
      } catch (...) {
        failures[r] = std::current_exception();
      }
    });
  }
  for (auto& t : threads) t.join();
  for (auto& f : failures)
    if (f) std::rethrow_exception(f);
}

TEST(ProcessGroup, SumsBroadcastsAndAgrees) {
  on_two_ranks([](ProcessGroup& group) {
    const int r = group.rank();
    std::vector<at::Tensor> sum{torch::full({3}, static_cast<double>(r + 1))};
    group.all_reduce_sum(sum, "test sum");
    EXPECT_TRUE(torch::equal(sum[0], torch::full({3}, 3.0)));
    std::vector<at::Tensor> b{torch::full({2}, static_cast<double>(10 * (r + 1)))};
    group.broadcast(b, 0, "test broadcast");
    EXPECT_TRUE(torch::equal(b[0], torch::full({2}, 10.0)));
    EXPECT_EQ(group.broadcast_bytes(r == 0 ? std::string("last.pt\0bytes", 13) : "", 0, "bytes"),
              std::string("last.pt\0bytes", 13));
    // Rank 1 failed its checks: rank 0 stops too, naming it; rank 1 rethrows its own error.
    std::exception_ptr own;
    if (r == 1) own = std::make_exception_ptr(Error::bad_input("data.h5: broken"));
    try {
      group.agree(own, "its input checks");
      ADD_FAILURE() << "rank " << r << " went on";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), Error::Kind::kBadInput);
      EXPECT_EQ(std::string(e.what()),
                r == 1 ? "data.h5: broken"
                       : "rank 0 of 2: stopped: rank 1 failed its input checks (see its error)");
    }
    group.agree(nullptr, "nothing");  // all fine: returns
  });
}

TEST(GradientReducer, SumsWeightedSliceGradientsToTheWholeBatchGradient) {
  // A small MLP; buckets of ~100 bytes, so several all-reduces are launched during backward.
  torch::manual_seed(3);
  const auto x = torch::randn({6, 5, 4});
  const auto y = torch::randn({6, 5, 3});
  auto make_net = [] {
    torch::manual_seed(11);
    return torch::nn::Sequential(torch::nn::Linear(4, 16), torch::nn::ReLU(),
                                 torch::nn::Linear(16, 3));
  };
  auto reference = make_net();
  torch::nn::functional::mse_loss(reference->forward(x), y).backward();
  std::vector<at::Tensor> expected;
  for (const auto& p : reference->parameters()) expected.push_back(p.grad().clone());

  on_two_ranks([&](ProcessGroup& group) {
    auto net = make_net();
    GradientReducer reducer(group, net->parameters(), 0.0001);
    EXPECT_GT(reducer.num_buckets(), 1);
    for (int repeat = 0; repeat < 2; ++repeat) {  // buffers are reused across steps
      for (auto& p : net->parameters()) p.mutable_grad() = at::Tensor();
      reducer.begin_step();
      // Uneven slices 4 + 2 of the batch of 6, weighted by windows.
      const int64_t begin = group.rank() == 0 ? 0 : 4, count = group.rank() == 0 ? 4 : 2;
      const auto loss = torch::nn::functional::mse_loss(net->forward(x.narrow(0, begin, count)),
                                                        y.narrow(0, begin, count));
      (loss * (static_cast<double>(count) / 6.0)).backward();
      reducer.finish_step();
      const auto params = net->parameters();
      for (size_t i = 0; i < params.size(); ++i) {
        EXPECT_TRUE(torch::allclose(params[i].grad(), expected[i], 1e-5, 1e-6)) << i;
      }
    }
  });
}

TEST(GradientReducer, RankWithoutBatchContributesZero) {
  on_two_ranks([&](ProcessGroup& group) {
    torch::manual_seed(5);
    auto net = torch::nn::Linear(3, 2);
    GradientReducer reducer(group, net->parameters(), 1);
    reducer.begin_step();
    if (group.rank() == 0) net->forward(torch::ones({1, 3})).sum().backward();
    reducer.finish_step();
    EXPECT_TRUE(torch::equal(net->bias.grad(), torch::ones({2})));
    EXPECT_TRUE(torch::equal(net->weight.grad(), torch::ones({2, 3})));
  });
}

TEST(ProcessGroup, NamesTheRankThatDidNotJoin) {
  const auto start = std::chrono::steady_clock::now();
  try {
    ProcessGroup group(rank_options(0, 3, free_port(), 1.0));
    FAIL() << "joined without ranks 1 and 2";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 0 of 3: rank(s) 1, 2 did not join the group at "
                                         "127.0.0.1:"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10);
}

}  // namespace
}  // namespace mp::train
