// Variables as typed values: the text a user writes is read once, to the same variable the
// agent's derived variables name.

#include "agent/learning/variable.h"

#include <gtest/gtest.h>

#include "agent/learning/derived_variables.h"

namespace bootstrap::learning {
namespace {

TEST(Variable, ParsesTheThreeForms) {
  EXPECT_EQ(*ParseVariable("y_l"), Variable::Surface("y_l"));
  EXPECT_EQ(*ParseVariable("d(y_p)"), Variable::Deriv("y_p"));
  EXPECT_EQ(*ParseVariable("y_l - y_p"), Variable::Diff("y_l", "y_p"));
  EXPECT_EQ(*ParseVariable(" y_l-y_p "), Variable::Diff("y_l", "y_p"));
  EXPECT_EQ(*ParseVariable("d( x_p )"), Variable::Deriv("x_p"));
}

TEST(Variable, NameIsTheCanonicalSpelling) {
  for (const char* text : {"y_l", "d(y_l)", "y_l - y_p"}) {
    auto v = ParseVariable(text);
    ASSERT_TRUE(v.ok()) << text;
    EXPECT_EQ(v->Name(), text);
  }
}

TEST(Variable, RejectsWhatIsNotAVariable) {
  for (const char* text : {"", "d()", "y_l -", "- y_p", "y_l + y_p", "d(y_l", "a - b - c"}) {
    auto v = ParseVariable(text);
    ASSERT_FALSE(v.ok()) << text;
    EXPECT_EQ(v.status().code(), p2p::StatusCode::kInvalidArgument);
    EXPECT_NE(v.status().message().find("y_l - y_p"), std::string::npos) << "names the forms";
  }
}

TEST(Variable, FindsTheDerivedVariableOfTheSameName) {
  const DerivedVariables derived({"y_l", "y_r", "x_p", "y_p"});
  for (int i = 0; i < derived.size(); ++i) {
    auto v = ParseVariable(derived.names()[static_cast<size_t>(i)]);
    ASSERT_TRUE(v.ok());
    EXPECT_EQ(derived.Find(*v), i);
  }
  EXPECT_EQ(derived.Find(Variable::Surface("y_l")), std::nullopt);
  EXPECT_EQ(derived.Find(Variable::Diff("y_p", "y_l")), std::nullopt);
}

}  // namespace
}  // namespace bootstrap::learning
