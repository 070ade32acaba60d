#include "config/solver_config.hpp"

#include <arkode/arkode_butcher_erk.h>

#include <iterator>

namespace arcmas {

bool is_fixed_step_method(const std::string& method) { return method == "rk4" || method == "arkode_erk_fixed"; }

bool erk_table_exists(const std::string& name) {
  // ARKODE's explicit tables, in the order of ARKODE_ERKTableID (looking an
  // unknown name up in ARKODE itself prints to stderr).
  static constexpr const char* kTables[] = {
      "ARKODE_HEUN_EULER_2_1_2", "ARKODE_BOGACKI_SHAMPINE_4_2_3", "ARKODE_ARK324L2SA_ERK_4_2_3",
      "ARKODE_ZONNEVELD_5_3_4", "ARKODE_ARK436L2SA_ERK_6_3_4", "ARKODE_SAYFY_ABURUB_6_3_4",
      "ARKODE_CASH_KARP_6_4_5", "ARKODE_FEHLBERG_6_4_5", "ARKODE_DORMAND_PRINCE_7_4_5",
      "ARKODE_ARK548L2SA_ERK_8_4_5", "ARKODE_VERNER_8_5_6", "ARKODE_FEHLBERG_13_7_8",
      "ARKODE_KNOTH_WOLKE_3_3", "ARKODE_ARK437L2SA_ERK_7_3_4", "ARKODE_ARK548L2SAb_ERK_8_4_5"};
  static_assert(std::size(kTables) == ARKODE_MAX_ERK_NUM - ARKODE_MIN_ERK_NUM + 1,
                "the table list follows the installed ARKODE's");
  for (const char* known : kTables)
    if (name == known) return true;
  return false;
}

}  // namespace arcmas
