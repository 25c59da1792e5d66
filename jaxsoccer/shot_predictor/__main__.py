import sys

from jaxsoccer.shot_predictor.study import main

sys.exit(main())
