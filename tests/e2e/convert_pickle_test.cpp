// scripts/convert_pickle.py on a made-up SMPL-style pickle (chumpy and scipy.sparse objects,
// Python 2 style latin1 strings) -> npz -> our body model loader and the `body` command.
// Needs Debian's /usr/bin/python3 with numpy; skipped (not faked) without it.
#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "body/body_model.h"
#include "core/process.h"
#include "support/cli.h"
#include "support/errors.h"
#include "support/files.h"

namespace mp::e2e {
namespace {
namespace fs = std::filesystem;
using mp::testing::expect_bad_input;
using mp::testing::read_text;
using mp::testing::run_cli;
using mp::testing::run_program_captured;

bool have_numpy() { return core::program_succeeds({"/usr/bin/python3", "-c", "import numpy"}); }

std::string converter() { return mp::testing::source_dir() + "/scripts/convert_pickle.py"; }

// Writes a pickle whose classes live in fake chumpy / scipy modules, as the SMPL release does.
const char* kMakePickle = R"PY(
import sys, types, pickle, numpy as np
ch = types.ModuleType('chumpy'); ch_ch = types.ModuleType('chumpy.ch')
class Ch(object):
    pass
Ch.__module__ = 'chumpy.ch'; ch_ch.Ch = Ch; sys.modules['chumpy'] = ch; sys.modules['chumpy.ch'] = ch_ch
sp = types.ModuleType('scipy'); sps = types.ModuleType('scipy.sparse'); spc = types.ModuleType('scipy.sparse.csc')
class csc_matrix(object):
    pass
csc_matrix.__module__ = 'scipy.sparse.csc'; spc.csc_matrix = csc_matrix
for name, m in [('scipy', sp), ('scipy.sparse', sps), ('scipy.sparse.csc', spc)]: sys.modules[name] = m
V = 48
rng = np.random.default_rng(0)
v = rng.normal(size=(V, 3)); v[:, 1] += 1.0
shapedirs = Ch(); shapedirs.__dict__['x'] = rng.normal(size=(V, 3, 10)) * 0.01
# J_regressor: joint i = mean of vertices 2i, 2i+1, stored as CSC (column-major nonzeros).
dense = np.zeros((24, V))
for i in range(24): dense[i, 2*i] = dense[i, 2*i+1] = 0.5
data, indices, indptr = [], [], [0]
for col in range(V):
    rows = np.nonzero(dense[:, col])[0]
    data += list(dense[rows, col]); indices += list(rows); indptr.append(len(data))
jreg = csc_matrix(); jreg.__dict__.update(dict(data=np.array(data), indices=np.array(indices, dtype=np.int32),
                                           indptr=np.array(indptr, dtype=np.int32), _shape=(24, V)))
weights = np.zeros((V, 24))
for i in range(24): weights[2*i, i] = weights[2*i+1, i] = 1.0
parents = [4294967295, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21]
model = dict(v_template=v, shapedirs=shapedirs, J_regressor=jreg, weights=weights,
             kintree_table=np.array([parents, list(range(24))], dtype=np.uint32),
             f=np.array([[0, 1, 2], [2, 3, 4]], dtype=np.uint32), J=dense @ v,
             posedirs=np.zeros((V, 3, 207)), bs_style='lbs')
with open(sys.argv[1], 'wb') as f: pickle.dump(model, f, protocol=2)
np.save(sys.argv[1] + '.jreg.npy', dense)
)PY";

TEST(ConvertPickle, SmplPickleBecomesALoadableBodyModel) {
  if (!have_numpy()) GTEST_SKIP() << "/usr/bin/python3 with numpy is not available";
  const std::string dir = ::testing::TempDir() + "/convert_pickle";
  fs::create_directories(dir);
  const std::string script = dir + "/make.py", pkl = dir + "/basicmodel_m.pkl",
                    npz = dir + "/smpl.npz";
  std::ofstream(script) << kMakePickle;
  ASSERT_EQ(core::run_program({"/usr/bin/python3", script, pkl}), 0);
  const int rc = core::run_program({"/usr/bin/python3", converter(), "--kind", "smpl", pkl, npz},
                                   {dir + "/out.txt", dir + "/out.txt"});
  ASSERT_EQ(rc, 0) << read_text(dir + "/out.txt");
  EXPECT_NE(read_text(dir + "/out.txt").find("wrote " + npz), std::string::npos);
  const auto model = body::BodyModel::load_npz(npz);
  EXPECT_EQ(model->num_vertices(), 48);
  EXPECT_EQ(model->parents(), body::smpl_parents());
  // The sparse regressor was densified correctly: joint 5 = mean of vertices 10 and 11.
  EXPECT_NEAR(model->j_regressor()[5][10].item<float>(), 0.5f, 1e-7);
  EXPECT_NEAR(model->j_regressor()[5][12].item<float>(), 0.f, 1e-7);
  EXPECT_EQ(model->shapedirs().sizes(), (std::vector<int64_t>{48, 3, 10}));
  // The CLI reads it too.
  const auto r = run_cli("body --body-model " + npz, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("48 vertices"), std::string::npos);
}

TEST(ConvertPickle, RejectsNonModelPicklesWithOneLine) {
  if (!have_numpy()) GTEST_SKIP() << "/usr/bin/python3 with numpy is not available";
  const std::string dir = ::testing::TempDir() + "/convert_pickle_bad";
  fs::create_directories(dir);
  std::ofstream(dir + "/junk.pkl") << "definitely not a pickle";
  const auto r = run_program_captured(
      {"/usr/bin/python3", converter(), "--kind", "smpl", dir + "/junk.pkl", dir + "/x.npz"}, dir);
  expect_bad_input(r, "error: " + dir + "/junk.pkl: not a readable pickle", {dir + "/x.npz"});
}

}  // namespace
}  // namespace mp::e2e
