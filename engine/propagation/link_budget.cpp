#include "propagation/link_budget.h"

#include "propagation/validation.h"

namespace skyrelay {

double received_power_dbm(double tx_power_dbm, double tx_gain_dbi, double rx_gain_dbi,
                          double total_loss_db) {
  require_finite_value(tx_power_dbm, "transmit power (dBm)");
  require_finite_value(tx_gain_dbi, "transmit antenna gain (dBi)");
  require_finite_value(rx_gain_dbi, "receive antenna gain (dBi)");
  require_finite_value(total_loss_db, "total loss (dB)");
  return tx_power_dbm + tx_gain_dbi + rx_gain_dbi - total_loss_db;
}

}  // namespace skyrelay
